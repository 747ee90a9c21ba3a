# Four-link branched chain, joints 2, 3, 4 all on link 1, type perp perp perp.
name: dnestarperpperpperp4
title: branched perp perp perp, links 2, 3, 4 on link 1
links:
  - {}  # joint 1 turns about the base z axis
  - {parent: 1, relation: perp}  # joint 2 perpendicular to joint 1, offset by link 1; on link 1
  - {parent: 1, relation: perp}  # joint 3 perpendicular to joint 1, offset by link 1; also on link 1
  - {parent: 1, relation: perp}  # joint 4 perpendicular to joint 1, offset by link 1; also on link 1
cog: 0
inertia: 0
gravity: all
meta:
  datetime: 14-Dec-2026 00:00:00
