# Four-link unbranched chain, type par par perpz.
name: dneparparperz4
title: par par perpz
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: par}  # joint 2 parallel to joint 1
  - {relation: par}  # joint 3 parallel to joint 2
  - {relation: perpz}  # joint 4 perpendicular to joint 3, along link 3 (axes intersect)
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
