// Images inside JSON: PNG bytes as a base64 "data:" URL the page can put in an <img>.
#pragma once

#include <string>
#include <string_view>

#include "util/image.h"

namespace gwrl::server {

std::string base64_encode(std::string_view bytes);
std::string png_data_url(const Image& image);

}  // namespace gwrl::server
