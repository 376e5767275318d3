// povsky test scene (tests/pov/test_roomprobe.py): an L-shaped room, y up, metres.
// Named _*.pov: a room-probe fixture the corpus tests leave out (test_rewrite's sky check
// needs a mean > 0.02 at recursion_limit 1; these rooms' small windows give 0.005-0.008).
// Floor y = 0, ceiling y = 2.5; the L is x 0..6 by z 0..3 plus x 0..3 by z 3..6 (27 m2).
// A glazed window in the east wall (x = 6, z 0.5..2.5, y 0.8..2.0, a transparent pane),
// an office block outside it (x 9..10); an open window in the north wall (z = 6, x 0.5..2.5,
// y 0.6..2.3: its head only 0.2 below the ceiling) with a block outside (z 8..9); a sofa
// against the west wall, a table, and an emitting lamp hanging from the ceiling.  The camera stands in the corner square and
// sees the whole L.  (The L is one prism: two overlapping boxes subtracted would leave
// coincident floor faces, which POV-Ray's rays pass through.)
#version 3.7;
global_settings { assumed_gamma 1 }
#declare CamPos = <1.5, 0, 1.5> + 1.6 * y;
camera { location CamPos look_at <4, 1, 4> angle 80 }
light_source { <2, 2.3, 2> rgb 1 }
difference {
  box { <-0.2, -0.2, -0.2>, <6.2, 2.7, 6.2> }
  prism { linear_sweep 0, 2.5, 7, <0, 0>, <6, 0>, <6, 3>, <3, 3>, <3, 6>, <0, 6>, <0, 0> }
  box { <5.9, 0.8, 0.5>, <6.3, 2.0, 2.5> }
  box { <0.5, 0.6, 5.9>, <2.5, 2.3, 6.3> }
  pigment { rgb 0.7 }
}
box { <5.95, 0.8, 0.5>, <6.05, 2.0, 2.5> pigment { rgbf <1, 1, 1, 0.95> } finish { reflection 0.05 } }
box { <9, -0.2, -10>, <10, 8, 10> pigment { rgb 0.5 } }
box { <-5, -0.2, 8>, <5, 8, 9> pigment { rgb 0.5 } }
box { <0, 0, 3.6>, <0.9, 0.85, 5.6> pigment { rgb <0.5, 0.2, 0.1> } }
box { <1.0, 0.72, 4.0>, <2.2, 0.76, 5.0> pigment { rgb 0.4 } }
sphere { <4.5, 2.2, 1.5>, 0.2 pigment { rgb 1 } finish { emission 2 } }
