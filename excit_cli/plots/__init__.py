"""The figures: optimize's and identify's PNG files, and the child process that draws them."""
