"""The command-line tools built on the library: render, compare, demo, bench, batch."""
