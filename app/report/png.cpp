#include "app/report/png.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace oph::report {

namespace {

// ---------------------------------------------------------------- checksums

std::array<std::uint32_t, 256> make_crc_table() {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t n = 0; n < 256; ++n) {
        std::uint32_t c = n;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
        table[n] = c;
    }
    return table;
}

const std::array<std::uint32_t, 256>& crc_table() {
    static const std::array<std::uint32_t, 256> table = make_crc_table();
    return table;
}

// ------------------------------------------------------------ deflate tables

constexpr std::array<std::uint16_t, 29> kLengthBase = {
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27,
    31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr std::array<std::uint8_t, 29> kLengthExtra = {
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr std::array<std::uint16_t, 30> kDistBase = {
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129,
    193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
constexpr std::array<std::uint8_t, 30> kDistExtra = {
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
// Order in which code-length code lengths are sent in a dynamic block header.
constexpr std::array<std::uint8_t, 19> kCodeLengthOrder = {
    16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

constexpr int kMinMatch = 3;
constexpr int kMaxMatch = 258;
constexpr int kWindow = 32768;

// ------------------------------------------------------------------ writing

class BitWriter {
public:
    explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}

    // Appends the `count` low bits of `value`, least significant first.
    void bits(std::uint32_t value, int count) {
        acc_ |= static_cast<std::uint64_t>(value) << fill_;
        fill_ += count;
        while (fill_ >= 8) {
            out_.push_back(static_cast<std::uint8_t>(acc_ & 0xFFu));
            acc_ >>= 8;
            fill_ -= 8;
        }
    }
    // Huffman codes are defined most significant bit first.
    void code(std::uint32_t code, int length) {
        std::uint32_t reversed = 0;
        for (int i = 0; i < length; ++i) reversed |= ((code >> i) & 1u) << (length - 1 - i);
        bits(reversed, length);
    }
    void align() {
        if (fill_ > 0) bits(0, 8 - fill_);
    }

private:
    std::vector<std::uint8_t>& out_;
    std::uint64_t acc_ = 0;
    int fill_ = 0;
};

void put_fixed_literal(BitWriter& w, int symbol) {
    if (symbol < 144) w.code(0x30u + static_cast<std::uint32_t>(symbol), 8);
    else if (symbol < 256) w.code(0x190u + static_cast<std::uint32_t>(symbol - 144), 9);
    else if (symbol < 280) w.code(static_cast<std::uint32_t>(symbol - 256), 7);
    else w.code(0xC0u + static_cast<std::uint32_t>(symbol - 280), 8);
}

void put_fixed_match(BitWriter& w, int length, int distance) {
    int li = static_cast<int>(kLengthBase.size()) - 1;
    while (kLengthBase[static_cast<std::size_t>(li)] > length) --li;
    put_fixed_literal(w, 257 + li);
    w.bits(static_cast<std::uint32_t>(length - kLengthBase[static_cast<std::size_t>(li)]),
           kLengthExtra[static_cast<std::size_t>(li)]);
    int di = static_cast<int>(kDistBase.size()) - 1;
    while (kDistBase[static_cast<std::size_t>(di)] > distance) --di;
    w.code(static_cast<std::uint32_t>(di), 5);
    w.bits(static_cast<std::uint32_t>(distance - kDistBase[static_cast<std::size_t>(di)]),
           kDistExtra[static_cast<std::size_t>(di)]);
}

void deflate_stored(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
    BitWriter w(out);
    std::size_t pos = 0;
    do {
        const std::size_t n = std::min<std::size_t>(size - pos, 65535);
        const bool last = pos + n == size;
        w.bits(last ? 1u : 0u, 1);
        w.bits(0u, 2);  // BTYPE 00: stored
        w.align();
        w.bits(static_cast<std::uint32_t>(n), 16);
        w.bits(static_cast<std::uint32_t>(~n & 0xFFFFu), 16);
        out.insert(out.end(), data + pos, data + pos + n);
        pos += n;
    } while (pos < size);
}

// One fixed-Huffman block with greedy LZ77 over hash chains.
void deflate_fixed(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
    BitWriter w(out);
    w.bits(1u, 1);  // BFINAL
    w.bits(1u, 2);  // BTYPE 01: fixed Huffman

    constexpr int kHashBits = 15;
    constexpr std::uint32_t kHashSize = 1u << kHashBits;
    constexpr int kMaxChain = 48;
    std::vector<std::int64_t> head(kHashSize, -1);
    std::vector<std::int64_t> prev(kWindow, -1);
    auto hash_at = [&](std::size_t p) {
        const std::uint32_t v = (static_cast<std::uint32_t>(data[p]) << 16) |
                                (static_cast<std::uint32_t>(data[p + 1]) << 8) | data[p + 2];
        return (v * 2654435761u) >> (32 - kHashBits);
    };
    auto insert = [&](std::size_t p) {
        if (p + kMinMatch > size) return;
        const std::uint32_t h = hash_at(p);
        prev[p & (kWindow - 1)] = head[h];
        head[h] = static_cast<std::int64_t>(p);
    };

    std::size_t pos = 0;
    while (pos < size) {
        int best_len = 0;
        std::size_t best_dist = 0;
        if (pos + kMinMatch <= size) {
            const std::size_t max_len = std::min<std::size_t>(kMaxMatch, size - pos);
            std::int64_t cand = head[hash_at(pos)];
            for (int chain = 0; chain < kMaxChain && cand >= 0; ++chain) {
                const std::size_t c = static_cast<std::size_t>(cand);
                const std::size_t dist = pos - c;
                if (dist > static_cast<std::size_t>(kWindow)) break;
                std::size_t len = 0;
                while (len < max_len && data[c + len] == data[pos + len]) ++len;
                if (static_cast<int>(len) > best_len) {
                    best_len = static_cast<int>(len);
                    best_dist = dist;
                    if (len == max_len) break;
                }
                const std::int64_t next = prev[c & (kWindow - 1)];
                if (next >= cand) break;  // slot recycled by a newer position
                cand = next;
            }
        }
        if (best_len >= kMinMatch) {
            put_fixed_match(w, best_len, static_cast<int>(best_dist));
            for (int i = 0; i < best_len; ++i) insert(pos + static_cast<std::size_t>(i));
            pos += static_cast<std::size_t>(best_len);
        } else {
            put_fixed_literal(w, data[pos]);
            insert(pos);
            ++pos;
        }
    }
    put_fixed_literal(w, 256);  // end of block
    w.align();
}

// ------------------------------------------------------------------ reading

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

class BitReader {
public:
    BitReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

    std::uint32_t bits(int count) {
        std::uint32_t value = 0;
        for (int i = 0; i < count; ++i) value |= static_cast<std::uint32_t>(bit()) << i;
        return value;
    }
    int bit() {
        if (byte_ >= size_) fail("deflate stream is truncated");
        const int b = (data_[byte_] >> bit_) & 1;
        if (++bit_ == 8) {
            bit_ = 0;
            ++byte_;
        }
        return b;
    }
    void align() {
        if (bit_ != 0) {
            bit_ = 0;
            ++byte_;
        }
    }
    std::size_t byte_pos() const { return byte_; }
    void skip_bytes(std::size_t n) { byte_ += n; }
    const std::uint8_t* ptr() const { return data_ + byte_; }
    std::size_t remaining_bytes() const { return byte_ <= size_ ? size_ - byte_ : 0; }

private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t byte_ = 0;
    int bit_ = 0;
};

// A canonical Huffman code: how many codes of each length, and the symbols in
// code order.  Decoding walks lengths 1..15, keeping the first code of each.
struct Huffman {
    std::array<int, 16> count{};
    std::vector<int> symbols;

    Huffman(const std::uint8_t* lengths, int n) {
        for (int s = 0; s < n; ++s) ++count[lengths[s]];
        count[0] = 0;
        int left = 1;
        for (int len = 1; len < 16; ++len) {
            left <<= 1;
            left -= count[static_cast<std::size_t>(len)];
            if (left < 0) fail("deflate stream has an over-subscribed Huffman code");
        }
        std::array<int, 16> offset{};
        for (int len = 1; len < 15; ++len)
            offset[static_cast<std::size_t>(len + 1)] =
                offset[static_cast<std::size_t>(len)] + count[static_cast<std::size_t>(len)];
        int total = 0;
        for (int len = 1; len < 16; ++len) total += count[static_cast<std::size_t>(len)];
        symbols.assign(static_cast<std::size_t>(total), 0);
        for (int s = 0; s < n; ++s)
            if (lengths[s] != 0) symbols[static_cast<std::size_t>(offset[lengths[s]]++)] = s;
    }

    int decode(BitReader& in) const {
        int code = 0;   // bits read so far, most significant first
        int first = 0;  // first code of the current length
        int index = 0;  // index of that code in `symbols`
        for (int len = 1; len < 16; ++len) {
            code |= in.bit();
            const int n = count[static_cast<std::size_t>(len)];
            if (code - first < n) return symbols[static_cast<std::size_t>(index + code - first)];
            index += n;
            first = (first + n) << 1;
            code <<= 1;
        }
        fail("deflate stream uses an undefined Huffman code");
    }
};

void inflate_block(BitReader& in, const Huffman& lit, const Huffman& dist,
                   std::vector<std::uint8_t>& out, std::size_t max_output) {
    for (;;) {
        if (out.size() > max_output) fail("deflate stream inflates beyond the expected size");
        const int sym = lit.decode(in);
        if (sym < 256) {
            out.push_back(static_cast<std::uint8_t>(sym));
        } else if (sym == 256) {
            return;
        } else {
            const int li = sym - 257;
            if (li >= static_cast<int>(kLengthBase.size())) fail("deflate stream has a bad length code");
            const std::size_t length = kLengthBase[static_cast<std::size_t>(li)] +
                                       in.bits(kLengthExtra[static_cast<std::size_t>(li)]);
            const int di = dist.decode(in);
            if (di >= static_cast<int>(kDistBase.size())) fail("deflate stream has a bad distance code");
            const std::size_t d = kDistBase[static_cast<std::size_t>(di)] +
                                  in.bits(kDistExtra[static_cast<std::size_t>(di)]);
            if (d > out.size()) fail("deflate stream refers before its start");
            const std::size_t from = out.size() - d;
            for (std::size_t i = 0; i < length; ++i) out.push_back(out[from + i]);
        }
    }
}

std::vector<std::uint8_t> inflate(const std::uint8_t* data, std::size_t size, std::size_t max_output,
                                  std::size_t* used) {
    std::vector<std::uint8_t> out;
    BitReader in(data, size);
    bool last = false;
    while (!last) {
        last = in.bit() != 0;
        const std::uint32_t type = in.bits(2);
        if (type == 0) {
            in.align();
            if (in.remaining_bytes() < 4) fail("deflate stream is truncated");
            const std::uint8_t* p = in.ptr();
            const std::uint32_t len = p[0] | (static_cast<std::uint32_t>(p[1]) << 8);
            const std::uint32_t nlen = p[2] | (static_cast<std::uint32_t>(p[3]) << 8);
            if ((len ^ 0xFFFFu) != nlen) fail("deflate stored block has a bad length");
            in.skip_bytes(4);
            if (in.remaining_bytes() < len) fail("deflate stream is truncated");
            if (out.size() + len > max_output) fail("deflate stream inflates beyond the expected size");
            out.insert(out.end(), in.ptr(), in.ptr() + len);
            in.skip_bytes(len);
        } else if (type == 1) {
            static const std::pair<Huffman, Huffman> fixed = [] {
                std::array<std::uint8_t, 288> ll{};
                for (int s = 0; s < 288; ++s)
                    ll[static_cast<std::size_t>(s)] = s < 144 ? 8 : s < 256 ? 9 : s < 280 ? 7 : 8;
                std::array<std::uint8_t, 30> dl{};
                dl.fill(5);
                return std::pair<Huffman, Huffman>(Huffman(ll.data(), 288), Huffman(dl.data(), 30));
            }();
            inflate_block(in, fixed.first, fixed.second, out, max_output);
        } else if (type == 2) {
            const int nlit = static_cast<int>(in.bits(5)) + 257;
            const int ndist = static_cast<int>(in.bits(5)) + 1;
            const int ncode = static_cast<int>(in.bits(4)) + 4;
            if (nlit > 286 || ndist > 30) fail("deflate dynamic block has too many codes");
            std::array<std::uint8_t, 19> cl{};
            for (int i = 0; i < ncode; ++i) cl[kCodeLengthOrder[static_cast<std::size_t>(i)]] =
                static_cast<std::uint8_t>(in.bits(3));
            const Huffman clcode(cl.data(), 19);
            std::array<std::uint8_t, 316> lengths{};
            int n = 0;
            while (n < nlit + ndist) {
                const int sym = clcode.decode(in);
                if (sym < 16) {
                    lengths[static_cast<std::size_t>(n++)] = static_cast<std::uint8_t>(sym);
                    continue;
                }
                std::uint8_t value = 0;
                int repeat = 0;
                if (sym == 16) {
                    if (n == 0) fail("deflate dynamic block repeats a missing length");
                    value = lengths[static_cast<std::size_t>(n - 1)];
                    repeat = 3 + static_cast<int>(in.bits(2));
                } else if (sym == 17) {
                    repeat = 3 + static_cast<int>(in.bits(3));
                } else {
                    repeat = 11 + static_cast<int>(in.bits(7));
                }
                if (n + repeat > nlit + ndist) fail("deflate dynamic block has too many lengths");
                while (repeat-- > 0) lengths[static_cast<std::size_t>(n++)] = value;
            }
            if (lengths[256] == 0) fail("deflate dynamic block has no end-of-block code");
            const Huffman lit(lengths.data(), nlit);
            const Huffman dist(lengths.data() + nlit, ndist);
            inflate_block(in, lit, dist, out, max_output);
        } else {
            fail("deflate stream has an invalid block type");
        }
    }
    in.align();
    *used = in.byte_pos();
    return out;
}

// ---------------------------------------------------------------- PNG chunks

constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    out.push_back(static_cast<std::uint8_t>(v >> 24));
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    out.push_back(static_cast<std::uint8_t>(v >> 8));
    out.push_back(static_cast<std::uint8_t>(v));
}

std::uint32_t get_u32(const std::uint8_t* p) {
    return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
           (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

void put_chunk(std::vector<std::uint8_t>& out, const char type[4],
               const std::vector<std::uint8_t>& data) {
    put_u32(out, static_cast<std::uint32_t>(data.size()));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data.begin(), data.end());
    put_u32(out, crc32(out.data() + start, out.size() - start));
}

int paeth(int a, int b, int c) {
    const int p = a + b - c;
    const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    if (pa <= pb && pa <= pc) return a;
    if (pb <= pc) return b;
    return c;
}

// The PNG filter predictor of byte i from its left (a), upper (b) and upper-left (c)
// neighbours; types 0-4 (PNG spec section 9). The caller has checked the type.
int predict(int type, int a, int b, int c) {
    switch (type) {
        case 1: return a;
        case 2: return b;
        case 3: return (a + b) / 2;
        case 4: return paeth(a, b, c);
        default: return 0;
    }
}

// Runs the predictor over one row: out = src - pred (filter, sign -1) or out = src + pred
// (unfilter, sign +1, in place: src == out, so `a` is read from the restored bytes, as the
// format requires). `prior` is the row above (restored), or zeros.
void apply_filter(int type, const std::uint8_t* src, const std::uint8_t* prior, std::size_t n, int bpp,
                  std::uint8_t* out, int sign) {
    const std::size_t step = static_cast<std::size_t>(bpp);
    for (std::size_t i = 0; i < n; ++i) {
        const int a = i >= step ? src[i - step] : 0;
        const int c = i >= step ? prior[i - step] : 0;
        out[i] = static_cast<std::uint8_t>(src[i] + sign * predict(type, a, prior[i], c));
    }
}

void filter_row(int type, const std::uint8_t* row, const std::uint8_t* prior, std::size_t n,
                int bpp, std::uint8_t* dst) {
    apply_filter(type, row, prior, n, bpp, dst, -1);
}

void unfilter_row(int type, std::uint8_t* row, const std::uint8_t* prior, std::size_t n, int bpp) {
    if (type < 0 || type > 4) fail("PNG row has an invalid filter type " + std::to_string(type));
    apply_filter(type, row, prior, n, bpp, row, +1);
}

void check_image(const Image& image) {
    if (image.width <= 0 || image.height <= 0)
        fail("image has a non-positive size " + std::to_string(image.width) + "x" +
             std::to_string(image.height));
    if (image.rgb.size() != static_cast<std::size_t>(image.width) *
                                static_cast<std::size_t>(image.height) * 3u)
        fail("image pixel buffer has " + std::to_string(image.rgb.size()) + " bytes, expected " +
             std::to_string(static_cast<std::size_t>(image.width) *
                            static_cast<std::size_t>(image.height) * 3u));
}

}  // namespace

Image make_image(int width, int height, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    Image img;
    img.width = std::max(width, 0);
    img.height = std::max(height, 0);
    img.rgb.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3u);
    for (std::size_t i = 0; i < img.rgb.size(); i += 3) {
        img.rgb[i] = r;
        img.rgb[i + 1] = g;
        img.rgb[i + 2] = b;
    }
    return img;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
    const auto& table = crc_table();
    std::uint32_t c = crc ^ 0xFFFFFFFFu;
    for (std::size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

std::uint32_t adler32(const std::uint8_t* data, std::size_t size, std::uint32_t adler) {
    constexpr std::uint32_t kMod = 65521;
    std::uint32_t a = adler & 0xFFFFu, b = adler >> 16;
    std::size_t i = 0;
    while (i < size) {
        // 5552 is the most bytes that cannot overflow 32 bits before the modulo.
        const std::size_t end = std::min(size, i + 5552);
        for (; i < end; ++i) {
            a += data[i];
            b += a;
        }
        a %= kMod;
        b %= kMod;
    }
    return (b << 16) | a;
}

std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t size, bool compress) {
    std::vector<std::uint8_t> out;
    out.reserve(compress ? size / 4 + 64 : size + size / 65535 * 5 + 16);
    // CMF 0x78: deflate, 32 KiB window.  FLG chosen so CMF*256+FLG is a multiple of 31.
    out.push_back(0x78);
    out.push_back(compress ? 0x5E : 0x01);
    if (compress) deflate_fixed(data, size, out);
    else deflate_stored(data, size, out);
    put_u32(out, adler32(data, size));
    return out;
}

std::vector<std::uint8_t> zlib_decompress(const std::uint8_t* data, std::size_t size, std::size_t max_output) {
    if (size < 6) fail("zlib stream is truncated");
    const unsigned cmf = data[0], flg = data[1];
    if ((cmf & 0x0Fu) != 8 || (cmf >> 4) > 7) fail("zlib stream is not deflate");
    if ((cmf * 256u + flg) % 31u != 0) fail("zlib header check failed");
    if (flg & 0x20u) fail("zlib stream needs a preset dictionary");
    std::size_t used = 0;
    std::vector<std::uint8_t> out = inflate(data + 2, size - 2, max_output, &used);
    if (out.size() > max_output) fail("deflate stream inflates beyond the expected size");
    if (2 + used + 4 > size) fail("zlib stream lacks its Adler-32");
    if (get_u32(data + 2 + used) != adler32(out.data(), out.size()))
        fail("zlib Adler-32 mismatch");
    return out;
}

std::vector<std::uint8_t> encode_png(const Image& image, bool compress) {
    check_image(image);
    const std::size_t stride = static_cast<std::size_t>(image.width) * 3u;
    const std::size_t h = static_cast<std::size_t>(image.height);
    std::vector<std::uint8_t> raw((stride + 1) * h);
    const std::vector<std::uint8_t> zeros(stride, 0);
    std::vector<std::uint8_t> trial(stride);
    for (std::size_t y = 0; y < h; ++y) {
        const std::uint8_t* row = image.rgb.data() + y * stride;
        const std::uint8_t* prior = y > 0 ? row - stride : zeros.data();
        std::uint8_t* dst = raw.data() + y * (stride + 1);
        int best = 0;
        if (compress) {
            // Usual heuristic: the filter with the smallest sum of |signed residual|.
            std::uint64_t best_cost = ~std::uint64_t{0};
            for (int type = 0; type <= 4; ++type) {
                filter_row(type, row, prior, stride, 3, trial.data());
                std::uint64_t cost = 0;
                for (std::uint8_t v : trial) cost += static_cast<std::uint64_t>(v < 128 ? v : 256 - v);
                if (cost < best_cost) {
                    best_cost = cost;
                    best = type;
                }
            }
        }
        dst[0] = static_cast<std::uint8_t>(best);
        filter_row(best, row, prior, stride, 3, dst + 1);
    }

    std::vector<std::uint8_t> out(kSignature.begin(), kSignature.end());
    std::vector<std::uint8_t> ihdr;
    put_u32(ihdr, static_cast<std::uint32_t>(image.width));
    put_u32(ihdr, static_cast<std::uint32_t>(image.height));
    ihdr.push_back(8);  // bit depth
    ihdr.push_back(2);  // colour type: RGB
    ihdr.push_back(0);  // compression: deflate
    ihdr.push_back(0);  // filter method 0
    ihdr.push_back(0);  // no interlace
    put_chunk(out, "IHDR", ihdr);
    put_chunk(out, "IDAT", zlib_compress(raw.data(), raw.size(), compress));
    put_chunk(out, "IEND", {});
    return out;
}

Image decode_png(const std::vector<std::uint8_t>& bytes) {
    if (bytes.size() < kSignature.size() ||
        !std::equal(kSignature.begin(), kSignature.end(), bytes.begin()))
        fail("not a PNG file (bad signature)");
    std::size_t pos = kSignature.size();
    bool have_header = false, have_end = false;
    std::uint32_t width = 0, height = 0;
    int color_type = 0;
    std::vector<std::uint8_t> idat;
    while (pos < bytes.size()) {
        if (bytes.size() - pos < 12) fail("PNG chunk is truncated");
        const std::uint32_t len = get_u32(bytes.data() + pos);
        if (len > bytes.size() - pos - 12) fail("PNG chunk is truncated");
        const std::uint8_t* type = bytes.data() + pos + 4;
        const std::uint8_t* data = type + 4;
        const std::string name(reinterpret_cast<const char*>(type), 4);
        if (crc32(type, len + 4u) != get_u32(data + len)) fail("PNG chunk " + name + " has a bad CRC");
        pos += 12u + len;
        if (!have_header && name != "IHDR") fail("PNG does not start with IHDR");
        if (name == "IHDR") {
            if (have_header || len != 13) fail("PNG has a malformed IHDR");
            have_header = true;
            width = get_u32(data);
            height = get_u32(data + 4);
            const int depth = data[8];
            color_type = data[9];
            if (width == 0 || height == 0 || width > 0x7FFFFFFFu || height > 0x7FFFFFFFu)
                fail("PNG has an invalid size");
            if (static_cast<std::uint64_t>(width) * height > (std::uint64_t{1} << 28))
                fail("PNG is too large");
            if (depth != 8) fail("unsupported PNG bit depth " + std::to_string(depth) + " (only 8)");
            if (color_type != 0 && color_type != 2 && color_type != 4 && color_type != 6)
                fail("unsupported PNG colour type " + std::to_string(color_type) +
                     " (only grey, grey+alpha, RGB, RGBA)");
            if (data[10] != 0 || data[11] != 0) fail("PNG uses an unknown compression/filter method");
            if (data[12] != 0) fail("unsupported interlaced PNG");
        } else if (name == "IDAT") {
            idat.insert(idat.end(), data, data + len);
        } else if (name == "IEND") {
            have_end = true;
            break;
        } else if (name == "PLTE") {
            // suggested palette for a truecolour image: ignore
        } else if ((type[0] & 0x20u) == 0) {
            fail("PNG has an unknown critical chunk " + name);
        }
    }
    if (!have_header) fail("PNG has no IHDR");
    if (!have_end) fail("PNG has no IEND");
    if (idat.empty()) fail("PNG has no IDAT");

    const int channels = color_type == 0 ? 1 : color_type == 2 ? 3 : color_type == 4 ? 2 : 4;
    const std::size_t stride = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
    std::vector<std::uint8_t> raw = zlib_decompress(idat.data(), idat.size(), (stride + 1) * height);
    if (raw.size() < (stride + 1) * height) fail("PNG image data is too short");

    Image img = make_image(static_cast<int>(width), static_cast<int>(height));
    const std::vector<std::uint8_t> zeros(stride, 0);
    for (std::size_t y = 0; y < height; ++y) {
        std::uint8_t* line = raw.data() + y * (stride + 1);
        std::uint8_t* row = line + 1;
        const std::uint8_t* prior = y > 0 ? row - (stride + 1) : zeros.data();
        unfilter_row(line[0], row, prior, stride, channels);
        std::uint8_t* dst = img.rgb.data() + y * static_cast<std::size_t>(width) * 3u;
        for (std::size_t x = 0; x < width; ++x) {
            const std::uint8_t* px = row + x * static_cast<std::size_t>(channels);
            int r = 0, g = 0, b = 0, a = 255;
            if (channels <= 2) r = g = b = px[0];
            else r = px[0], g = px[1], b = px[2];
            if (channels == 2) a = px[1];
            if (channels == 4) a = px[3];
            auto over_white = [a](int v) { return static_cast<std::uint8_t>((v * a + 255 * (255 - a) + 127) / 255); };
            dst[x * 3] = over_white(r);
            dst[x * 3 + 1] = over_white(g);
            dst[x * 3 + 2] = over_white(b);
        }
    }
    return img;
}

void write_png(const Image& image, const std::string& path, bool compress) {
    std::vector<std::uint8_t> bytes;
    try {
        bytes = encode_png(image, compress);
    } catch (const std::exception& e) {
        throw std::runtime_error("write_png: '" + path + "': " + e.what());
    }
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("write_png: cannot open '" + path + "' for writing");
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) throw std::runtime_error("write_png: failed writing '" + path + "'");
}

Image read_png(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("read_png: cannot open '" + path + "'");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (f.bad()) throw std::runtime_error("read_png: failed reading '" + path + "'");
    try {
        return decode_png(bytes);
    } catch (const std::exception& e) {
        throw std::runtime_error("read_png: '" + path + "': " + e.what());
    }
}

}  // namespace oph::report
