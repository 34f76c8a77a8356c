"""The application: the ``dexter-drake`` command line, its report tables and plots, Meshcat
playback and graphviz diagrams. Plots and tables draw the plain data the experiments return."""

__all__ = ["cli", "commands", "diagrams", "fusion_plot", "playback", "plots", "report"]
