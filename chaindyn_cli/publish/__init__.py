"""Documents: notation (sympy printers), layout and rendering (Jinja), PDF builds. Strings in, strings out."""
