// jointdq: Joint Damage Index (JDI) measurement for sawcut joints of concrete pavements.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/allocator.h"
#include "core/error.h"
#include "core/openmp_policy.h"

namespace jointdq::app {
namespace {
std::vector<std::string>& InvocationStore() {
  static std::vector<std::string> args;
  return args;
}
}  // namespace

void SetInvocation(int argc, char** argv) { InvocationStore().assign(argv, argv + argc); }
const std::vector<std::string>& Invocation() { return InvocationStore(); }

}  // namespace jointdq::app

int main(int argc, char** argv) {
  jointdq::UseSleepingOpenMpThreads(argv);
  jointdq::KeepFreedMemoryForReuse();
  jointdq::app::SetInvocation(argc, argv);
  CLI::App app{
      "jointdq measures raveling and spalling damage at sawcut joints of concrete pavements and\n"
      "reports the Joint Damage Index JDI(%) = damaged area / (3 x L x Dmax).\n"
      "Run 'jointdq COMMAND --help' for the options of a command.",
      "jointdq"};
  app.set_version_flag("--version", std::string(JOINTDQ_VERSION));
  app.require_subcommand(1);
  app.fallthrough();
  spdlog::set_pattern("%^%l%$: %v");
  jointdq::app::AddQuantifyCommand(app);
  jointdq::app::AddSynthCommand(app);
#ifdef JOINTDQ_HAVE_SEGMENT
  jointdq::app::AddTrainCommand(app);
  jointdq::app::AddImportWeightsCommand(app);
  jointdq::app::AddAverageModelsCommand(app);
  jointdq::app::AddSegmentCommand(app);
  jointdq::app::AddEvaluate2dCommand(app);
  jointdq::app::AddRunCommand(app);
  jointdq::app::AddDemoCommand(app);
#endif
  jointdq::app::AddReconstructCommand(app);
  jointdq::app::AddHistoryCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a usage error (unknown flag, bad value) exits 1 like every
    // other bad input, after CLI11's message.
    return app.exit(e) == 0 ? 0 : 1;
  } catch (const jointdq::InputError& e) {
    std::fprintf(stderr, "jointdq: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "jointdq: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jointdq: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
