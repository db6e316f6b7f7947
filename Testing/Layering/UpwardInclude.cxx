// Compiled as part of Detection (Testing/Layering/CMakeLists.txt). Detection lies below
// Registration, so this include must fail: the build reports "No such file".
#include "Registration/FluoroCTRegistration.h"
