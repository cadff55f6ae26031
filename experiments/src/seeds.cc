#include "pettwin/experiments/seeds.h"

#include <array>
#include <random>

namespace pettwin::experiments {

std::uint64_t SeedFor(std::uint64_t seed, Stream stream) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(stream)};
  std::array<std::uint32_t, 2> words{};
  sequence.generate(words.begin(), words.end());
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

sim::TwinSeeds TwinSeedsFor(std::uint64_t seed) {
  return {SeedFor(seed, Stream::kAsBuilt), SeedFor(seed, Stream::kEncoders),
          SeedFor(seed, Stream::kSampling)};
}

}  // namespace pettwin::experiments
