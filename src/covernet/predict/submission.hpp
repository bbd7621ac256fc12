#pragma once
// The nuScenes prediction challenge's submission file: a JSON list of
//   {"instance": str, "sample": str, "prediction": [M][T][2] numbers (global x, y, m),
//    "probabilities": [M] numbers}
// (nuscenes/eval/prediction/data_classes.py Prediction.serialize). Reading validates each
// record like the devkit and more (see validate()); writing validates first and writes
// the file whole or not at all.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/predict/prediction.hpp"

namespace covernet::predict {

// Parses `text` (named `where` in errors). Throws InputError naming `where`, the record
// (index and, once known, token) and what is wrong: not JSON (a hint when Python's
// NaN/Infinity literals are the cause), not a list, missing or mistyped keys, wrong
// shapes, non-finite or negative values, too many modes, a token given twice.
std::vector<Prediction> parse_submission(const std::string& text, const std::string& where,
                                         const PredictionChecks& checks = {});

std::vector<Prediction> read_submission(const std::filesystem::path& path,
                                        const PredictionChecks& checks = {});

// One record, keys in the devkit's order (instance, sample, prediction, probabilities).
nlohmann::ordered_json to_json(const Prediction& prediction);

// The whole submission as JSON text (one record per line, numbers round-trip exactly).
std::string submission_text(const std::vector<Prediction>& predictions);

// Validates every prediction with `checks` (and that no token repeats), then writes
// atomically (temporary file + rename).
void write_submission(const std::filesystem::path& path, const std::vector<Prediction>& predictions,
                      const PredictionChecks& checks = {});

}  // namespace covernet::predict
