// A CLI source that reaches into a stage: check_layers.cmake must reject it.
#include "autorig/field/discretize.h"
