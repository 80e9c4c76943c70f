// Trial orders and counterbalancing.
//   sequential: the conditions as listed, repeat after repeat;
//   random:     each repeat a new shuffle of the conditions (PsychoPy's "random");
//   fullRandom: all conditions x repeats shuffled together (PsychoPy's "fullRandom").
// The balanced Latin square (Williams 1949) orders n treatments so that each comes first
// once per n rows and each follows every other exactly once: row 0 is 0, 1, n-1, 2, n-2, ...
// and row r adds r modulo n. For odd n the square alone cannot balance first-order carry-over,
// so its mirror rows follow (2n rows).
#pragma once

#include <string>
#include <vector>

#include "app/trials/seeded_rng.hpp"

namespace oph::trials {

enum class Order { Sequential, Random, FullRandom };

/// "sequential", "random", "fullRandom"; nullptr-free: throws std::invalid_argument naming
/// the value and the three choices.
Order parse_order(const std::string& name);
const char* to_string(Order order);

/// Indices into `conditions` conditions, `repeats` times each, in `order`.
std::vector<int> order_trials(int conditions, int repeats, Order order, SeededRng& rng);

/// The rows of the balanced Latin square for n treatments (n rows for even n, 2n for odd).
std::vector<std::vector<int>> balanced_latin_square(int n);

/// The row of that square for participant `index` (0-based: index modulo the row count).
std::vector<int> latin_square_row(int n, int index);

}  // namespace oph::trials
