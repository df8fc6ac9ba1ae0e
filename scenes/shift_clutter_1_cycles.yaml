# shift_clutter_1 (printed-sheet clutter over 0.4 of the table texture, a texture the
# pretraining never showed) rendered by Cycles (BlenderProc, the photoreal extra) instead of
# the rasteriser: the test domain of the experiment domain_gap (issue 39).
base: shift_clutter_1
name: shift_clutter_1_cycles
render:
  backend: blenderproc
