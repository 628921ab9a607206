"""Reading run folders and drawing what they learned: ``collect`` (finding runs), ``table``
(the success table), ``figures`` and ``plots`` (drawing), ``evaluate`` (`lash evaluate`).
Nothing here trains; the training layers use only the drawing primitives of ``figures``."""
