# Four-link unbranched chain, type par perpz perp.
name: dneparperzperp4
title: par perpz perp
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: par}  # joint 2 parallel to joint 1
  - {relation: perpz}  # joint 3 perpendicular to joint 2, along link 2 (axes intersect)
  - {relation: perp}  # joint 4 perpendicular to joint 3, offset by link 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
