"""Tests of the breakline service layer: surface builds, inputs, products, storage and the CLI."""
