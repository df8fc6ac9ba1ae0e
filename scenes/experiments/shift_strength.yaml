# Cheaper shifts on the rasteriser (issue 39): the streams of ycbv_novel and, on the same
# seeds (the same layouts, poses and camera paths), each shift at two strengths: lighting
# (intensity, direction, colour temperature), printed-sheet clutter on the table and walls,
# the RGB sensor (noise, blur, exposure), the test objects' colours against their templates.
# `ossid analyze shift RUN/results.json --plot F.png` gives, per shift and strength, the
# pretrained detector's drop and what is left of it after OSSID.
# Run: ossid experiment shift_strength --out runs/shift_strength --workers 2
name: shift_strength
description: >-
  The pretrained detector's drop and OSSID's recovery against the strength of a lighting,
  texture, sensor or object-appearance shift on the rasteriser.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=30]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: scene
    label: shift
    levels: [ycbv_novel, shift_light_1, shift_light_2, shift_clutter_1, shift_clutter_2,
             shift_sensor_1, shift_sensor_2, shift_appearance_1, shift_appearance_2]
streams: 3
seed: 13800
tiny:
  levels: [[ycbv_novel, shift_clutter_2]]
