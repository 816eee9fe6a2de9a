#pragma once
// A DscMethod straight from a model file's contents, on the fast path only (no torch): how a
// build without LibTorch loads models, and how the torch network's snapshot is made.
#include <string>

#include "method_impl.hpp"

namespace dsc::model {

// The method running `blob` on the fast path. Throws dsc::Error "<source_name>: ..." when a
// weight is missing, repeated or of the wrong size for the blob's configuration (without a
// source name: the bare message).
DscMethod method_from_blob(ModelBlob blob, const std::string& source_name);

}  // namespace dsc::model
