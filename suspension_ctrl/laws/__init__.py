"""The control laws, one module each; :mod:`suspension_ctrl.registry` maps strategy names to them."""
