# Three-link unbranched chain, type perpz par (published: header reproduced exactly).
name: dneperzpar3
title: 3 link perpz parallel
links:
  - {}  # joint 1 turns about the base z axis
  - {relation: perpz}  # joint 2 perpendicular to joint 1, along link 1 (axes intersect)
  - {relation: par}  # joint 3 parallel to joint 2
cog: 0
inertia: 0
gravity: all
meta:
  mfilename: mar21perzpar3
  outfilename: dneperzpar3.org
  datetime: 21-Mar-2025 16:03:37
  # Where the published document is wrong (checked against it by tests/test_corrections.py):
  corrections:
    - 'B(1,1), the coefficient of $\dot{\theta}_1\dot{\theta}_2$ in $\tau_1$: the published entry has terms in $s_2$, $\sin(\theta_2 - \theta_3)$ and $\frac{3}{2}\,s_{23}$; the right value is $-2\,C(2,1)$.'
    - 'B(1,2), the coefficient of $\dot{\theta}_1\dot{\theta}_3$ in $\tau_1$: the published entry has $c_2\,c_3$ where $c_{23}$ belongs; the right value is $2\,L_{cog3}\,m_3\,c_{23}\,(L_{cog3}\,s_{23} + L_2\,s_2)$.'
