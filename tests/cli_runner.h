#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "pettwin/app/cli.h"
#include "temp_dir.h"

namespace pettwin::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline CliResult RunPettwin(const std::vector<std::string>& args) {
  std::ostringstream out;
  std::ostringstream err;
  const int code = app::RunCli(args, out, err);
  return {code, out.str(), err.str()};
}

}  // namespace pettwin::testing
