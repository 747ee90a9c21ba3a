# Four-link branched chain, joints 2 and 4 both on link 1, type perpz par perp.
name: dnehookperzparperp4
title: branched perpz par perp, links 2, 4 on link 1
links:
  - {}  # joint 1 turns about the base z axis
  - {parent: 1, relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect); on link 1
  - {parent: 2, relation: par}  # joint 3 parallel to joint 2; on link 2
  - {parent: 1, relation: perp}  # joint 4 perpendicular to joint 1, offset by link 1; also on link 1
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
