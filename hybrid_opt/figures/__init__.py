"""Figures of the thesis reproduced with the project's tools."""


def figure_function(figure, number: str):
    """``fig_N_M(out_path, *, fast=False)``: one thesis figure drawn by a generic ``figure``.

    ``figure(number, out_path, fast=fast)`` draws from a per-figure settings table and
    returns ``{"path", "caption", "facts"}``.
    """

    def make(out_path, *, fast: bool = False) -> dict:
        return figure(number, out_path, fast=fast)

    make.__name__ = "fig_" + number.replace(".", "_")
    make.__doc__ = f"Figure {number} of the thesis (see :data:`SETTINGS`); writes ``out_path``."
    return make
