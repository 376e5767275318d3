#ifndef (B_INC)
#declare B_INC = 1;
#declare B_Color = <0.7, 0.7, 0.2>;
#include "c.inc"
#end
