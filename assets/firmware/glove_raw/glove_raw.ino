// glovetwin `raw` protocol firmware (assets/glove-raw-protocol.md) for an Arduino-class board
// (Uno, Nano, Pro Micro…) with an MPU-6050 6-axis IMU on I²C (SDA/SCL, address 0x68) on the
// back of the hand and two flex sensors in voltage dividers on A0 (index) and A1 (thumb).
//
// Sends one line per sample at 200 Hz, 115200 baud:
//   $GT,<seq>,<t_us>,<gx>,<gy>,<gz>,<ax>,<ay>,<az>,<index>,<thumb>*<CS>\r\n
// Counts are the sensor's own: gyro ±2000 °/s (16.4 counts per °/s), accel ±8 g (4096 counts
// per g), flex 10-bit ADC — what glovetwin's `imu6` profile reads (calibrate the flex range
// with `teleop --calibrate-grip`, or give `--grip-open/--grip-closed`). Axes must match the hand
// frame (x forward along the fingers, y to the left, z up out of the back of the hand): mount
// the board that way, or swap/negate below.

#include <Wire.h>

const uint8_t MPU = 0x68;
const unsigned long PERIOD_US = 5000;  // 200 Hz

uint32_t seq = 0;
unsigned long next_us;

void writeRegister(uint8_t reg, uint8_t value) {
  Wire.beginTransmission(MPU);
  Wire.write(reg);
  Wire.write(value);
  Wire.endTransmission();
}

void setup() {
  Serial.begin(115200);
  Wire.begin();
  Wire.setClock(400000);
  writeRegister(0x6B, 0x00);  // PWR_MGMT_1: wake up, internal clock
  writeRegister(0x1A, 0x03);  // CONFIG: 44 Hz digital low-pass
  writeRegister(0x1B, 0x18);  // GYRO_CONFIG: ±2000 °/s
  writeRegister(0x1C, 0x10);  // ACCEL_CONFIG: ±8 g
  next_us = micros();
}

int16_t read16() {
  int16_t hi = Wire.read();
  int16_t lo = Wire.read();
  return (hi << 8) | lo;
}

// Appends text to the line and folds it into the checksum.
char line[128];
uint8_t len;
uint8_t checksum;

void put(const char *s) {
  while (*s && len < sizeof(line) - 6) {
    checksum ^= (uint8_t)*s;
    line[len++] = *s++;
  }
}

void putInt(long v) {
  char buf[12];
  ltoa(v, buf, 10);
  put(",");
  put(buf);
}

void putUnsigned(unsigned long v) {
  char buf[12];
  ultoa(v, buf, 10);
  put(",");
  put(buf);
}

void loop() {
  // Fixed rate: wait for the next slot (micros() wraps every ~71.6 min; the receiver unwraps).
  while ((long)(micros() - next_us) < 0) {
  }
  next_us += PERIOD_US;
  unsigned long t_us = micros();

  Wire.beginTransmission(MPU);
  Wire.write(0x3B);  // ACCEL_XOUT_H: accel x/y/z, temperature, gyro x/y/z
  Wire.endTransmission(false);
  Wire.requestFrom(MPU, (uint8_t)14);
  int16_t ax = read16(), ay = read16(), az = read16();
  read16();  // temperature
  int16_t gx = read16(), gy = read16(), gz = read16();
  int index = analogRead(A0);
  int thumb = analogRead(A1);

  len = 0;
  checksum = 0;
  line[len++] = '$';
  put("GT");
  putUnsigned(seq++);
  putUnsigned(t_us);
  putInt(gx);
  putInt(gy);
  putInt(gz);
  putInt(ax);
  putInt(ay);
  putInt(az);
  putInt(index);
  putInt(thumb);
  const char hex[] = "0123456789ABCDEF";
  line[len++] = '*';
  line[len++] = hex[checksum >> 4];
  line[len++] = hex[checksum & 0x0F];
  line[len++] = '\r';
  line[len++] = '\n';
  Serial.write((const uint8_t *)line, len);
}
