# Four-link branched chain, joints 2 and 4 both on link 1, type par par perpz.
name: dnehookparparperz4
title: branched par par perpz, links 2, 4 on link 1
links:
  - {}  # joint 1 turns about the base z axis
  - {parent: 1, relation: par}  # joint 2 parallel to joint 1; on link 1
  - {parent: 2, relation: par}  # joint 3 parallel to joint 2; on link 2
  - {parent: 1, relation: perpz}  # joint 4 perpendicular to joint 1, along link 1 (axes intersect); also on link 1
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
