"""The view's colours: one per robot state, the faulty body, and the sensed type of a contact.

The GIF/MP4 drawing (:mod:`acr_des.view.figure`) and the browser player
(:mod:`acr_des.view.player`) both read them, so a state has one colour everywhere.
"""

STATE_COLORS = {
    "at_home": "#dcdcdc",
    "resting": "#9e9e9e",
    "going_to_dig": "#1f78b4",
    "digging": "#6a3d9a",
    "going_home": "#33a02c",
    "turning": "#ff7f00",
    "pushing": "#e31a1c",
}
FAULT_COLOR = "#3b3b3b"
SENSED_COLORS = {"robot": "#e7298a", "wall": "#a6761d"}
