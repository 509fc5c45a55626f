"""Appearance models that turn production parameters into optical properties.

:func:`get_liquid` resolves a liquid by name (the registry of built-in liquids,
:func:`scatterlab.materials.liquids.registry`) or by the path of a recipe file.
"""

from scatterlab.materials.apple_juice import apple_juice_optics
from scatterlab.materials.liquids import Liquid, LiquidModel, LiquidParameter, built_in, names
from scatterlab.materials.milk import milk_optics
from scatterlab.materials.recipe import load_recipe


def get_liquid(name: str) -> LiquidModel:
    """A built-in liquid (``juice``, ``milk``, …) or the liquid of a recipe file (``*.json``).

    Parameters
    ----------
    name : str
        A liquid's name or a recipe's path.

    Returns
    -------
    LiquidModel
        Its parameters, their ranges and its optics function.
    """
    if str(name).lower().endswith(".json"):
        return load_recipe(name)
    return built_in(name)


__all__ = ["Liquid", "LiquidModel", "LiquidParameter", "apple_juice_optics", "get_liquid", "load_recipe",
           "milk_optics", "names"]
