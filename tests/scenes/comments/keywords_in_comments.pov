// sky_sphere { pigment { rgb 1 } }
// light_source { <0, 10, 0> color rgb 100 }
/* block comments nest in POV-Ray:
   /* background { rgb 1 } */
   global_settings { radiosity { count 1000 } }  still inside the outer comment
*/
#version 3.7;
global_settings { assumed_gamma 1 } // radiosity {
camera { location <0, 1, -4> look_at <0, 0.5, 0> } /* " a quote in a comment */
light_source { <2, 4, -3> color rgb 1 } // }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } /* } */ }
