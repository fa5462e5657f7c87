"""Named CasADi symbols and expressions of a model, for tools that build their own problems: the
interface face of :mod:`glider_casadi.symbols` (which the model builder uses too)."""

from glider_casadi.symbols import ModelSymbols, model_symbols, parameter_expression, select_parameters, sx_model

__all__ = ["ModelSymbols", "model_symbols", "parameter_expression", "select_parameters", "sx_model"]
