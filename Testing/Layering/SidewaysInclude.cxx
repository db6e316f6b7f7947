// Compiled as part of Similarity, which does not link Optimization (both sit on Core):
// this include must fail.
#include "Optimization/CmaEs.h"
