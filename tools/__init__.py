"""Developer tools beside the product, not installed: they import the core, never the reverse."""
