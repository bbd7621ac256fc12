#pragma once
// A zlib stream (RFC 1950/1951) for PNG scanlines of flat-coloured rasters, built for
// speed rather than size: one fixed-Huffman block whose only matches are runs against
// the byte one row above and the pixel to the left. Map layers and boxes are large
// regions of one colour, so nearly every byte is in such a run; a general LZ77 search
// (zlib) spends most of its time looking for matches these rasters do not have.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace covernet::raster::detail {

// Appends the zlib stream of `data` (PNG scanlines, filter bytes included, each
// `row_bytes` long) to `out`. Matches reach back `row_bytes` (when <= 32768) and
// `pixel_bytes`.
void deflate_runs(std::span<const std::uint8_t> data, std::size_t row_bytes, std::size_t pixel_bytes,
                  std::vector<std::uint8_t>& out);

}  // namespace covernet::raster::detail
