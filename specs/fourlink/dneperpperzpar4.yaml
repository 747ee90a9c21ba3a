# Four-link unbranched chain, type perp perpz par.
name: dneperpperzpar4
title: perp perpz par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: perpz}  # joint 3 perpendicular to joint 2, along link 2 (axes intersect)
  - {relation: par}  # joint 4 parallel to joint 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
