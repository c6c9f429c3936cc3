// A parallel loop over indices for the stages' independent work items (frames, frame pairs,
// planes of a sweep, rows of a filter).
#pragma once

#include <functional>

namespace jointdq {

// Runs fn(i) for every i in [0, n) once, on min(threads, n) threads (inline when that is 1).
// Indices are handed out one at a time, so items of uneven cost balance; each must write only
// its own results. An exception from fn is rethrown: inline at once, on threads once they have
// all finished (the first one caught; the other indices still run).
void ParallelFor(int n, int threads, const std::function<void(int)>& fn);

}  // namespace jointdq
