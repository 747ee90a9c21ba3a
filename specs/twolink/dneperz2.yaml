# Two-link open chain, type perpz: joint 2 perpendicular to joint 1, along link 1 (axes intersect).
name: dneperz2
title: perpz
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect)
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
