# Four-link unbranched chain, type perpz perp par.
name: dneperzperppar4
title: perpz perp par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect)
  - {relation: perp}  # joint 3 perpendicular to joint 2, offset by link 2
  - {relation: par}  # joint 4 parallel to joint 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
