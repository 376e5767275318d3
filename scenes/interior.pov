// povsky bundled scene: a daylit living room (after Nimeroff, Simoncelli & Dorsey 1994).
//
// Units: metres.  Frame: y-up, north = +z, east = +x (POV-Ray's sunpos.inc convention).
// Room interior: x 0..5 (west..east), z 0..4 (south..north), y 0..2.8 (floor..ceiling).
// Windows (open holes, no glass, thin white frames and mullions):
//   * south wall (the z = 0 side, facing -z): a wide window, x 0.9..3.9, y 0.5..2.3
//   * west wall  (the x = 0 side, facing -x): a window,      z 1.0..3.0, y 0.8..2.3
// so the sun shines in from the south-east through noon to the west at sunset.
// Walls: ochre-red north wall, blue west wall, cream east and south walls, white ceiling,
// wooden floor.  Outside: a grey-green ground plane that reflects light in.
// Lighting: daylight only -- no light_source.  The sky_sphere, background and radiosity
// block below are this scene's own; povsky removes them and lights the room with its sky.
// Materials: diffuse only (no ambient, no reflection, no glass) so radiosity stays fast.

#version 3.7;

global_settings {
  assumed_gamma 1.0
  max_trace_level 5
  radiosity {
    pretrace_start 0.08
    pretrace_end 0.02
    count 80
    nearest_count 5
    error_bound 0.8
    recursion_limit 2
    low_error_factor 0.5
    gray_threshold 0
    minimum_reuse 0.015
    brightness 1
  }
}

#default { finish { ambient 0 diffuse 0.8 } }

// The scene's own sky (a user's simple daytime gradient; povsky replaces it).
background { rgb <0.55, 0.65, 0.85> }
sky_sphere {
  pigment {
    gradient y
    color_map {
      [0.0 rgb <0.85, 0.88, 0.95>]
      [0.4 rgb <0.45, 0.60, 0.90>]
      [1.0 rgb <0.25, 0.40, 0.85>]
    }
  }
  emission rgb 1.5
}

// Camera: standing in the south-east corner, looking north-west, so the west window
// (with sky and ground beyond) and the ochre north wall are in view; the south window
// is just out of view on the left and throws its light onto the floor and north wall.
camera {
  perspective
  location <4.6, 1.55, 0.45>
  look_at  <1.0, 1.05, 3.3>
  right    x*4/3
  up       y
  angle    70
}

// ---------------------------------------------------------------------------
// Dimensions
#declare RoomW = 5.0;   // x extent (west -> east)
#declare RoomD = 4.0;   // z extent (south -> north)
#declare RoomH = 2.8;   // y extent
#declare WallT = 0.20;  // wall thickness

// South window (in the z = 0 wall), west window (in the x = 0 wall)
#declare SWinX0 = 0.9;  #declare SWinX1 = 3.9;
#declare SWinY0 = 0.5;  #declare SWinY1 = 2.3;
#declare WWinZ0 = 1.0;  #declare WWinZ1 = 3.0;
#declare WWinY0 = 0.8;  #declare WWinY1 = 2.3;

// ---------------------------------------------------------------------------
// Materials (linear colours, assumed_gamma 1.0)
#declare T_Ochre   = texture { pigment { rgb <0.70, 0.28, 0.08> } }
#declare T_Blue    = texture { pigment { rgb <0.10, 0.22, 0.60> } }
#declare T_Cream   = texture { pigment { rgb <0.78, 0.72, 0.58> } }
#declare T_Ceiling = texture { pigment { rgb <0.85, 0.85, 0.85> } }
#declare T_Frame   = texture { pigment { rgb <0.80, 0.80, 0.78> } }
#declare T_Floor   = texture {
  pigment {                       // planks running east-west
    gradient z
    color_map {
      [0.00 rgb <0.40, 0.22, 0.10>]
      [0.92 rgb <0.46, 0.27, 0.13>]
      [0.92 rgb <0.22, 0.12, 0.06>]
      [1.00 rgb <0.22, 0.12, 0.06>]
    }
    scale 0.18
  }
}
#declare T_Wood    = texture { pigment { rgb <0.35, 0.20, 0.09> } }
#declare T_Sofa    = texture { pigment { rgb <0.15, 0.40, 0.22> } }
#declare T_Rug     = texture { pigment { rgb <0.65, 0.60, 0.45> } }
#declare T_Books1  = texture { pigment { rgb <0.60, 0.12, 0.10> } }
#declare T_Books2  = texture { pigment { rgb <0.15, 0.30, 0.50> } }
#declare T_Books3  = texture { pigment { rgb <0.70, 0.60, 0.25> } }
#declare T_Ground  = texture { pigment { rgb <0.22, 0.27, 0.18> } }

// ---------------------------------------------------------------------------
// Outside ground (a little below the floor so the two never coincide)
plane { y, -0.05 texture { T_Ground } }

// Floor slab (top at y = 0)
box { <0, -0.30, 0>, <RoomW, 0, RoomD> texture { T_Floor } }

// Ceiling slab, overlapping the walls so no sky leaks in at the corners
box { <-WallT, RoomH, -WallT>, <RoomW + WallT, RoomH + 0.25, RoomD + WallT> texture { T_Ceiling } }

// South wall (z = -WallT .. 0), faces -z, with the wide window
difference {
  box { <-WallT, -0.30, -WallT>, <RoomW + WallT, RoomH + 0.01, 0> }
  box { <SWinX0, SWinY0, -WallT - 0.1>, <SWinX1, SWinY1, 0.1> }
  texture { T_Cream }
}

// West wall (x = -WallT .. 0), faces -x, with a window
difference {
  box { <-WallT, -0.30, -WallT>, <0, RoomH + 0.01, RoomD + WallT> }
  box { <-WallT - 0.1, WWinY0, WWinZ0>, <0.1, WWinY1, WWinZ1> }
  texture { T_Blue }
}

// North wall (z = RoomD .. RoomD + WallT), no window
box { <-WallT, -0.30, RoomD>, <RoomW + WallT, RoomH + 0.01, RoomD + WallT> texture { T_Ochre } }

// East wall (x = RoomW .. RoomW + WallT), no window
box { <RoomW, -0.30, -WallT>, <RoomW + WallT, RoomH + 0.01, RoomD + WallT> texture { T_Cream } }

// Window frames and mullions (5 cm bars set in the middle of the wall)
#declare FB = 0.05;   // bar width
union {
  // south window: frame + two vertical mullions + one transom
  box { <SWinX0, SWinY0, -0.13>, <SWinX1, SWinY0 + FB, -0.07> }
  box { <SWinX0, SWinY1 - FB, -0.13>, <SWinX1, SWinY1, -0.07> }
  box { <SWinX0, SWinY0, -0.13>, <SWinX0 + FB, SWinY1, -0.07> }
  box { <SWinX1 - FB, SWinY0, -0.13>, <SWinX1, SWinY1, -0.07> }
  box { <SWinX0 + 1.0 - FB/2, SWinY0, -0.13>, <SWinX0 + 1.0 + FB/2, SWinY1, -0.07> }
  box { <SWinX0 + 2.0 - FB/2, SWinY0, -0.13>, <SWinX0 + 2.0 + FB/2, SWinY1, -0.07> }
  box { <SWinX0, 1.85 - FB/2, -0.13>, <SWinX1, 1.85 + FB/2, -0.07> }
  // west window: frame + one vertical mullion + one transom
  box { <-0.13, WWinY0, WWinZ0>, <-0.07, WWinY0 + FB, WWinZ1> }
  box { <-0.13, WWinY1 - FB, WWinZ0>, <-0.07, WWinY1, WWinZ1> }
  box { <-0.13, WWinY0, WWinZ0>, <-0.07, WWinY1, WWinZ0 + FB> }
  box { <-0.13, WWinY0, WWinZ1 - FB>, <-0.07, WWinY1, WWinZ1> }
  box { <-0.13, WWinY0, (WWinZ0 + WWinZ1)/2 - FB/2>, <-0.07, WWinY1, (WWinZ0 + WWinZ1)/2 + FB/2> }
  box { <-0.13, 1.85 - FB/2, WWinZ0>, <-0.07, 1.85 + FB/2, WWinZ1> }
  texture { T_Frame }
}

// ---------------------------------------------------------------------------
// Furniture

// Rug
box { <1.4, 0, 1.2>, <3.6, 0.01, 2.9> texture { T_Rug } }

// Table: 1.6 x 0.9 m top at 0.75 m, centred at (2.5, 2.05)
#declare TableX = 2.5;  #declare TableZ = 2.05;
union {
  box { <-0.80, 0.71, -0.45>, <0.80, 0.75, 0.45> }
  cylinder { <-0.72, 0, -0.37>, <-0.72, 0.71, -0.37>, 0.035 }
  cylinder { < 0.72, 0, -0.37>, < 0.72, 0.71, -0.37>, 0.035 }
  cylinder { <-0.72, 0,  0.37>, <-0.72, 0.71,  0.37>, 0.035 }
  cylinder { < 0.72, 0,  0.37>, < 0.72, 0.71,  0.37>, 0.035 }
  texture { T_Wood }
  translate <TableX, 0, TableZ>
}

// Chair: seat 0.45 x 0.45 at 0.45 m, back on the -z side; origin at seat centre on floor
#declare Chair = union {
  box { <-0.22, 0.42, -0.22>, <0.22, 0.46, 0.22> }
  box { <-0.22, 0.46, -0.22>, <0.22, 0.90, -0.19> }
  cylinder { <-0.19, 0, -0.19>, <-0.19, 0.42, -0.19>, 0.02 }
  cylinder { < 0.19, 0, -0.19>, < 0.19, 0.42, -0.19>, 0.02 }
  cylinder { <-0.19, 0,  0.19>, <-0.19, 0.42,  0.19>, 0.02 }
  cylinder { < 0.19, 0,  0.19>, < 0.19, 0.42,  0.19>, 0.02 }
  texture { T_Wood }
}
object { Chair translate <TableX - 0.40, 0, TableZ - 0.70> }                 // south side
object { Chair rotate y*180 translate <TableX + 0.35, 0, TableZ + 0.72> }     // north side
object { Chair rotate y*-90 translate <TableX - 1.10, 0, TableZ + 0.05> }     // west end

// Sofa against the north wall, east part
union {
  box { <0.00, 0.10, 0.00>, <2.00, 0.45, 0.85> }      // seat block
  box { <0.00, 0.10, 0.65>, <2.00, 0.90, 0.85> }      // back
  box { <0.00, 0.10, 0.00>, <0.20, 0.65, 0.85> }      // arms
  box { <1.80, 0.10, 0.00>, <2.00, 0.65, 0.85> }
  box { <0.05, 0.00, 0.05>, <1.95, 0.10, 0.80> texture { T_Wood } }  // plinth
  texture { T_Sofa }
  translate <2.6, 0, RoomD - 0.83>   // back sunk 2 cm into the wall: no gap
}

// Bookshelf against the north wall, west corner: 1.2 m wide, 2.0 m tall, 0.35 m deep
#declare ShelfX0 = 0.25;
union {
  difference {
    box { <0, 0, 0>, <1.2, 2.0, 0.35> }
    box { <0.03, 0.03, -0.01>, <1.17, 1.97, 0.33> }
  }
  #declare I = 1;
  #while (I < 5)
    box { <0.03, I*0.4 - 0.015, 0>, <1.17, I*0.4 + 0.015, 0.33> }
    #declare I = I + 1;
  #end
  texture { T_Wood }
  translate <ShelfX0, 0, RoomD - 0.34>   // back panel (1 cm) sunk into the wall: no gap
}
// books: a few blocks per shelf
#declare J = 0;
#while (J < 5)
  union {
    box { <0.06, 0, 0.05>, <0.40, 0.30, 0.30> texture { T_Books1 } }
    box { <0.42, 0, 0.05>, <0.70, 0.26, 0.30> texture { T_Books2 } }
    box { <0.75, 0, 0.05>, <1.10, 0.32, 0.30> texture { T_Books3 } }
    #if (mod(J, 2) = 1) translate <0.06, 0, 0> #end
    translate <ShelfX0, J*0.4 + 0.03 + (J > 0 ? 0.015 : 0), RoomD - 0.34>
  }
  #declare J = J + 1;
#end

// Low cabinet under the west window
box { <-0.02, 0, 1.3>, <0.45, 0.55, 2.7> texture { T_Cream } }   // set into the wall: no gap
