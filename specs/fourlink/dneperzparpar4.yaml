# Four-link unbranched chain, type perpz par par.
name: dneperzparpar4
title: perpz par par
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect)
  - {relation: par}  # joint 3 parallel to joint 2
  - {relation: par}  # joint 4 parallel to joint 3
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
