#include "autorig/core/upward.h"
