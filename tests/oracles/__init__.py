"""Reference implementations the tests trust, kept apart from the library they check."""
