# Four-link branched chain, joints 3 and 4 both on link 2, type perp perp perpz.
name: dneforkperpperpperz4
title: branched perp perp perpz, links 3, 4 on link 2
links:
  - {}  # joint 1 turns about the base z axis
  - {parent: 1, relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1; on link 1
  - {parent: 2, relation: perp}  # joint 3 perpendicular to joint 2, offset by link 2; on link 2
  - {parent: 2, relation: perpz}  # joint 4 perpendicular to joint 2, along link 2 (axes intersect); also on link 2
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
