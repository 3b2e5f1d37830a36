"""The lab's steels, drilling fluids and rocks: the steel–fluid–rock combinations of a table."""

STEELS = ("G105", "S135")
FLUIDS = ("WBM", "OBM")
ROCKS = ("sandstone", "shale", "limestone")
#: every combination, ``STEEL/FLUID/ROCK``, in the order the tables list them
ALL_COMBOS = tuple(f"{s}/{f}/{r}" for s in STEELS for f in FLUIDS for r in ROCKS)
