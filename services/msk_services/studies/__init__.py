"""Studies: a base spec and its variants, solved as jobs side by side
(docs/decisions/0035-studies.md)."""
