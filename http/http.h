// cpp-httplib, included the one way that works beside Eigen: httplib.h pulls in
// <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#pragma once

#include <Eigen/Core>
#include <httplib.h>
