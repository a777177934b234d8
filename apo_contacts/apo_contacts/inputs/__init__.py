"""The input-checking layer: one module per file kind, each rule written once.

- ``files``: reading a named file as text or JSON (unreadable, a folder, non-UTF-8,
  malformed, too deeply nested): always an ``InputError`` of one line.
- ``values``: the typed field checks every kind uses (finite numbers in a range, strings,
  lists, mappings), with the field's place in the message.
- ``model``: the model JSON of formats.md, as ``apo execute``, ``apo plot`` and the
  executor node read it.

The scene (``apo_contacts.scene``), observation CSV (``apo_cspace.io``), bag metadata
(``apo_msgs_py.bagmeta``), MCAP structure (``apo_msgs_py.bagcheck``) and image messages
(``apo_perception.msgcheck``) checkers build on these. Outputs: ``apo_contacts.outputs``.
"""
