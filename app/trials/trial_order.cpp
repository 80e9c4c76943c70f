#include "app/trials/trial_order.hpp"

#include <stdexcept>
#include <utility>

namespace oph::trials {

Order parse_order(const std::string& name) {
    if (name == "sequential") return Order::Sequential;
    if (name == "random") return Order::Random;
    if (name == "fullRandom") return Order::FullRandom;
    throw std::invalid_argument("order = '" + name + "': expected sequential, random or fullRandom");
}

const char* to_string(Order order) {
    switch (order) {
        case Order::Sequential: return "sequential";
        case Order::Random: return "random";
        case Order::FullRandom: return "fullRandom";
    }
    return "?";
}

std::vector<int> order_trials(int conditions, int repeats, Order order, SeededRng& rng) {
    if (conditions < 1 || repeats < 1)
        throw std::invalid_argument("order_trials: " + std::to_string(conditions) + " conditions, " +
                                    std::to_string(repeats) + " repeats: both must be at least 1");
    std::vector<int> out;
    out.reserve(static_cast<std::size_t>(conditions) * static_cast<std::size_t>(repeats));
    for (int r = 0; r < repeats; ++r) {
        std::vector<int> one(static_cast<std::size_t>(conditions));
        for (int c = 0; c < conditions; ++c) one[static_cast<std::size_t>(c)] = c;
        if (order == Order::Random) rng.shuffle(one);
        out.insert(out.end(), one.begin(), one.end());
    }
    if (order == Order::FullRandom) rng.shuffle(out);
    return out;
}

std::vector<std::vector<int>> balanced_latin_square(int n) {
    if (n < 1) throw std::invalid_argument("balanced_latin_square: n = " + std::to_string(n) + ": must be at least 1");
    // row 0: 0, 1, n-1, 2, n-2, ... (alternately the next from the front and from the back)
    std::vector<int> first(static_cast<std::size_t>(n));
    for (int j = 0, lo = 1, hi = n - 1; j < n; ++j) {
        if (j == 0)
            first[0] = 0;
        else if (j % 2 == 1)
            first[static_cast<std::size_t>(j)] = lo++;
        else
            first[static_cast<std::size_t>(j)] = hi--;
    }
    std::vector<std::vector<int>> rows;
    for (int r = 0; r < n; ++r) {
        std::vector<int> row(static_cast<std::size_t>(n));
        for (int j = 0; j < n; ++j) row[static_cast<std::size_t>(j)] = (first[static_cast<std::size_t>(j)] + r) % n;
        rows.push_back(row);
    }
    if (n % 2 == 1) {  // the mirror rows: copied first, as appending may move the rows
        for (int r = 0; r < n; ++r) {
            std::vector<int> mirror(rows[static_cast<std::size_t>(r)].rbegin(), rows[static_cast<std::size_t>(r)].rend());
            rows.push_back(std::move(mirror));
        }
    }
    return rows;
}

std::vector<int> latin_square_row(int n, int index) {
    if (index < 0) throw std::invalid_argument("latin_square_row: participant index " + std::to_string(index) + " < 0");
    const std::vector<std::vector<int>> rows = balanced_latin_square(n);
    return rows[static_cast<std::size_t>(index) % rows.size()];
}

}  // namespace oph::trials
