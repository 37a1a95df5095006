# A ROS-installed environment for the VTVL SIL: ROS 2 Jazzy from the official image (rclpy, ros2cli,
# rosbag2 available), the project's non-ROS Python dependencies in a venv that sees the system ROS
# packages, and the packages under src/ built with colcon.
#
#   docker build -f docker/Dockerfile -t vtvl-sil .
#   docker run --rm -it vtvl-sil ./scripts/run_sil.py --plot
#
# (It could not be built where it was written — no Docker engine there; the pip-wheel setup of
# scripts/bootstrap is what CI exercises.)
FROM ros:jazzy-ros-base

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-venv python3-pip ros-jazzy-rmw-fastrtps-cpp ros-jazzy-rosbag2-storage-mcap \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /vtvl
COPY . /vtvl

# Non-ROS requirements only: the image's own rclpy and messages take the place of the ros-jazzy wheels.
RUN python3 -m venv --system-site-packages /vtvl/.venv \
    && grep -v '^ros-jazzy-' requirements.txt > /tmp/req.txt \
    && /vtvl/.venv/bin/pip install --no-cache-dir -r /tmp/req.txt \
    && for p in src/*/; do /vtvl/.venv/bin/pip install --no-deps --no-build-isolation -e "$p"; done \
    && /vtvl/.venv/bin/python -c "import sys; print(sys.version)" > /vtvl/.venv/.bootstrap-stamp.docker

RUN . /opt/ros/jazzy/setup.sh && cd ros_ws && colcon build --base-paths src

ENV VTVL_IN_VENV=1 PATH=/vtvl/.venv/bin:$PATH RMW_IMPLEMENTATION=rmw_fastrtps_cpp
ENTRYPOINT ["/bin/bash", "-c", "source /opt/ros/jazzy/setup.bash && source /vtvl/ros_ws/install/setup.bash && exec \"$@\"", "--"]
CMD ["./scripts/run_sil.py", "--plot"]
