# Four-link unbranched chain, type perp perpz perp.
name: dneperpperzperp4
title: perp perpz perp
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: perpz}  # joint 3 perpendicular to joint 2, along link 2 (axes intersect)
  - {relation: perp}  # joint 4 perpendicular to joint 3, offset by link 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
