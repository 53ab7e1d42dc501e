/*
 * Preloaded with fakenect in the kinect tests.
 *
 * Debian's libfreenect_sync.so needs freenect_camera_to_world, which fakenect's
 * libfreenect.so does not define, so importing the `freenect` binding under fakenect
 * fails with "undefined symbol: freenect_camera_to_world". The binding never calls it
 * (and neither does this plugin); this stub only completes the symbol table. It
 * reports failure, as the real function would without a device's registration data.
 */
typedef struct _freenect_device freenect_device;

int freenect_camera_to_world(freenect_device *dev, int cx, int cy, int wz, double *wx,
                             double *wy)
{
    (void)dev;
    (void)cx;
    (void)cy;
    (void)wz;
    *wx = 0.0;
    *wy = 0.0;
    return -1;
}
