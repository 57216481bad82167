"""Developer tools beside the product (not installed): they may import the core, never the reverse."""
