"""The control laws, one module each; :mod:`suspension_ctrl.registry` maps strategy names to them."""

#: The public submodules (imported on use: importing the package loads none of them).
__all__ = ["add", "base", "feb", "groundhook", "mix1", "passive", "sh_add", "skyhook"]
