"""Figures of the thesis reproduced with the project's tools."""
