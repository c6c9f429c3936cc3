// How the OpenMP runtime under libtorch waits, for a process that runs other work beside it.
#pragma once

namespace jointdq {

// Makes OpenMP's idle threads sleep instead of spinning (OMP_WAIT_POLICY=PASSIVE). libgomp, the
// runtime libtorch's threads come from, spins an idle thread on its core after every parallel
// region by default; it reads the policy once, when it loads, before main. `jointdq run` segments
// the frames beside the structure from motion, and there the spinning took the cores the
// reconstruction needed: with it, running both side by side was slower than one after the
// other (a 50-frame joint: 76.9 s against 75.0 s; sleeping, 63.0 s). The network's results do
// not depend on the policy.
//
// Call first thing in main, with main's argv: when the variable is unset it is set and the
// program image is started again in this process (execv of /proc/self/exe, same arguments,
// same pid), so this returns only once the policy is in place, or when it cannot be (not
// Linux, or the exec failed: the program then goes on spinning). A policy the user set is kept,
// and then nothing is started again (under valgrind, set it: docs/development.md).
void UseSleepingOpenMpThreads(char** argv);

}  // namespace jointdq
