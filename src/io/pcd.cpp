#include "dsc/io.hpp"
