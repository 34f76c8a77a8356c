"""dexter_drake: Hart & Grupen's conditioning-based control of the bimanual humanoid Dexter, in Drake."""

__version__ = "0.2.0"
