//! SVG figures (plotters' SVG backend), shared by every command that draws.
