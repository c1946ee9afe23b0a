"""Tests of the HTTP API breakline_api, against the real server process."""
