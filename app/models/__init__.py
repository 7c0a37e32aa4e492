"""Project state for the editor (Qt signals, no widgets)."""
from .project import BarState, ProjectModel, dance_digest

__all__ = ["BarState", "ProjectModel", "dance_digest"]
