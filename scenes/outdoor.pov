// povsky bundled scene: a garden pavilion with a few buildings and trees, under open sky.
//
// Units: metres.  Frame: **z-up** (as in many CAD-exported POV-Ray scenes): ground plane at
// z = 0, north = +y.  POV-Ray is left-handed, so with up = +z and north = +y,
// east = up x north = -x and west = +x.  The camera below keeps POV-Ray's usual
// left-handed view (up z, direction y, right -x*4/3): looking north, east (-x) is on
// the right of the image, as it would be in reality.  povsky reads the up axis from the
// camera's `sky` vector.
// Content: a round pavilion (platform, six columns, conical roof) at (0, 9), a gravel path,
// a cream house with a gable roof to the north-east, a tall grey block to the north-west,
// a low brick shed, and three trees (trunk + crown).  The camera stands south of the
// pavilion looking north; the horizon is in the lower half of the image, sky above.
// Lighting: daylight only (no light_source).  The sky_sphere, background and radiosity
// block are this scene's own; povsky removes them and lights the scene with its sky.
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

// The scene's own sky (a user's simple daytime gradient, here along z; povsky replaces it).
background { rgb <0.55, 0.65, 0.85> }
sky_sphere {
  pigment {
    gradient z
    color_map {
      [0.0 rgb <0.85, 0.88, 0.95>]
      [0.3 rgb <0.45, 0.60, 0.90>]
      [1.0 rgb <0.20, 0.35, 0.80>]
    }
  }
  emission rgb 1.5
}

// Camera: z-up.  `sky z` tells POV-Ray (and povsky) which way is up; up z / direction y /
// right -x*4/3 is the left-handed camera (4:3) for a z-up world.
camera {
  perspective
  location <3.0, -6.0, 1.6>
  look_at  <-0.5, 9.0, 3.6>
  sky      z
  up       z
  direction y
  right    -x*4/3
  angle    62
}

// ---------------------------------------------------------------------------
// Materials (linear colours, assumed_gamma 1.0)
#declare T_Ground = texture { pigment { rgb <0.20, 0.26, 0.14> } }
#declare T_Gravel = texture { pigment { rgb <0.52, 0.47, 0.40> } }
#declare T_Stone  = texture { pigment { rgb <0.62, 0.60, 0.56> } }
#declare T_White  = texture { pigment { rgb <0.82, 0.82, 0.80> } }
#declare T_Roof   = texture { pigment { rgb <0.55, 0.18, 0.08> } }
#declare T_Cream  = texture { pigment { rgb <0.78, 0.70, 0.52> } }
#declare T_Slate  = texture { pigment { rgb <0.22, 0.24, 0.28> } }
#declare T_Grey   = texture { pigment { rgb <0.45, 0.48, 0.55> } }
#declare T_Brick  = texture { pigment { rgb <0.50, 0.20, 0.12> } }
#declare T_Dark   = texture { pigment { rgb <0.06, 0.07, 0.08> } }
#declare T_Bark   = texture { pigment { rgb <0.25, 0.15, 0.08> } }
#declare T_Leaves = texture { pigment { rgb <0.10, 0.30, 0.07> } }

// ---------------------------------------------------------------------------
// Ground and path
plane { z, 0 texture { T_Ground } }
box { <-0.8, -6, 0>, <0.8, 6.6, 0.02> texture { T_Gravel } }   // path from the south

// Pavilion at (0, 9): round platform, six columns, ring beam, conical roof with a finial
#declare PavX = 0;  #declare PavY = 9;  #declare PavR = 2.6;
union {
  cylinder { <0, 0, 0>, <0, 0, 0.30>, PavR + 0.3 texture { T_Stone } }
  cylinder { <0, 0, 0.30>, <0, 0, 0.45>, PavR texture { T_Stone } }
  #declare I = 0;
  #while (I < 6)
    union {
      cylinder { <PavR - 0.3, 0, 0.45>, <PavR - 0.3, 0, 2.90>, 0.14 }
      box { <PavR - 0.48, -0.18, 0.45>, <PavR - 0.12, 0.18, 0.65> }   // column base
      rotate z*(I*60 + 30)
      texture { T_White }
    }
    #declare I = I + 1;
  #end
  difference {                                                     // ring beam
    cylinder { <0, 0, 2.90>, <0, 0, 3.20>, PavR }
    cylinder { <0, 0, 2.80>, <0, 0, 3.30>, PavR - 0.45 }
    texture { T_White }
  }
  cone { <0, 0, 3.20>, PavR + 0.45, <0, 0, 4.90>, 0 texture { T_Roof } }
  sphere { <0, 0, 4.95>, 0.14 texture { T_White } }
  translate <PavX, PavY, 0>
}

// Cream house to the north-east (east = -x): 10 x 7 m, 6 m eaves, gable roof
#declare Window = box { <-0.5, -0.2, -0.7>, <0.5, 0.2, 0.7> }
union {
  difference {
    box { <-5, -3.5, 0>, <5, 3.5, 6> }
    #declare I = 0;
    #while (I < 4)
      object { Window translate <-3.75 + I*2.5, -3.5, 1.6> }
      object { Window translate <-3.75 + I*2.5, -3.5, 4.4> }
      #declare I = I + 1;
    #end
    texture { T_Cream }
  }
  union {                                                      // dark panes, set back 15 cm
    #declare I = 0;
    #while (I < 4)
      box { <-0.5, -3.36, 0.9>, <0.5, -3.34, 2.3> translate <-3.75 + I*2.5, 0, 0> }
      box { <-0.5, -3.36, 3.7>, <0.5, -3.34, 5.1> translate <-3.75 + I*2.5, 0, 0> }
      #declare I = I + 1;
    #end
    texture { T_Dark }
  }
  prism {                                        // gable roof: triangle swept along x
    linear_sweep linear_spline
    -5.3, 5.3, 4,
    <-4.0, 0>, <4.0, 0>, <0, 3.2>, <-4.0, 0>
    rotate z*90       // profile (y, z), ridge along x
    texture { T_Slate }
    translate <0, 0, 6>
  }
  translate <-13, 22, 0>
}

// Tall grey block to the north-west (west = +x): 8 x 8 m, 14 m high, window bands
union {
  box { <-4, -4, 0>, <4, 4, 14> texture { T_Grey } }
  #declare I = 0;
  #while (I < 4)
    box { <-4.05, -4.05, 2.0 + I*3.2>, <4.05, 4.05, 3.2 + I*3.2> texture { T_Dark } }
    #declare I = I + 1;
  #end
  box { <-4.2, -4.2, 14>, <4.2, 4.2, 14.4> texture { T_White } }
  translate <11, 30, 0>
}

// Low brick shed west of the path
box { <0, 0, 0>, <3.5, 2.5, 2.4> texture { T_Brick } rotate z*15 translate <5.5, 13, 0> }
box { <-0.2, -0.2, 2.4>, <3.7, 2.7, 2.6> texture { T_Slate } rotate z*15 translate <5.5, 13, 0> }

// Trees: trunk + two-sphere crown
#macro Tree(P, H)
  union {
    cone { <0, 0, 0>, 0.22*H/6, <0, 0, 0.65*H>, 0.12*H/6 texture { T_Bark } }
    sphere { <0, 0, 0.70*H>, 0.30*H texture { T_Leaves } }
    sphere { <0.12*H, 0.08*H, 0.88*H>, 0.20*H texture { T_Leaves } }
    translate P
  }
#end
Tree(<-4.5, 6.0, 0>, 6.5)
Tree(< 7.0, 7.0, 0>, 5.0)
Tree(<-3.0, 17.5, 0>, 8.0)
