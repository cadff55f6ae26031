#include <iostream>
#include <string>
#include <vector>

#include "pettwin/app/cli.h"

int main(int argc, char** argv) {
  return pettwin::app::RunCli(std::vector<std::string>(argv + 1, argv + argc), std::cout,
                              std::cerr);
}
