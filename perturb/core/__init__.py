"""Records and passes shared by every problem class: derivation steps (:mod:`.steps`), read-only
containers (:mod:`.frozen`)."""
