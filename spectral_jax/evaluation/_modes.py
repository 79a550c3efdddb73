"""Evaluation facts a config needs, without JAX: the white modes of SPEC §1."""

#: ``reference``: every ΔE uses the dense white (Y = 100); ``represented``: the white is the
#: represented illuminant's own (SPEC §1).
WHITE_MODES = ("reference", "represented")
