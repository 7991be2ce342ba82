// The navigation sensors' registry entries, listed by hand (STYLE.md section 4).
#include "sim/nav/nav_sensors.h"

#include "sim/nav/nav_models.h"

namespace auvkit::sim {

std::vector<SensorType> nav_sensor_types() {
  return {nav::dvl_type(),       nav::imu_type(),  nav::ahrs_type(), nav::depth_type(),
          nav::altimeter_type(), nav::gnss_type(), nav::usbl_type(), nav::lbl_type()};
}

}  // namespace auvkit::sim
