# Four-link unbranched chain, type perp par perpz.
name: dneperpparperz4
title: perp par perpz
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1
  - {relation: par}  # joint 3 parallel to joint 2
  - {relation: perpz}  # joint 4 perpendicular to joint 3, along link 3 (axes intersect)
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
