#pragma once
// The simulator reports bad input like the node does (targets/common).
#include "input_error.hpp"
