# The demo's recipe until the `ossid` recipe replaces it (issue 36, item 3): the OSSID
# recipe without the support plane, carried labels and the own-label rule, and the colour bar at 0.6 (what
# scenes/adapt_object_guard.yaml held at commit 862743f; its history: docs/notebook/).
base: ossid
name: object_guard
adapt:
  crop:
    cascade: false
  accept:
    colour: 0.6
    support: null
  carry:
    frames: 0
  resolve:
    own: null
  rounds:
    freeze_at: 0   # every weight trains, as then
