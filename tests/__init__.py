"""The Breakline test suite, a package so that its helpers import by their path from the repository root."""
