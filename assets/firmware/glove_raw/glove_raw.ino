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
//
// Feedback: the host sends `$GF,<seq>,<pattern>*<CS>\r\n` lines (contact C, held H, limited S,
// lost L, regained R); a vibration motor on pin MOTOR_PIN (through a transistor, with a
// flyback diode) plays each pattern without blocking the sampling: pulses timed by millis().

#include <Wire.h>

const uint8_t MPU = 0x68;
const unsigned long PERIOD_US = 5000;  // 200 Hz
const uint8_t MOTOR_PIN = 9;           // PWM: the strength is the duty cycle

// A pattern: up to 3 pulses of `on_ms`, `off_ms` apart, at `strength` (0-255).
struct Pattern {
  char code;
  uint8_t pulses;
  uint16_t on_ms;
  uint16_t off_ms;
  uint8_t strength;
};
const Pattern PATTERNS[] = {
    {'C', 1, 60, 0, 200},    // contact: one short pulse
    {'H', 2, 60, 80, 255},   // held: two short pulses
    {'S', 1, 400, 0, 110},   // limited: a long, weak buzz
    {'L', 3, 250, 150, 255}, // lost: three long pulses
    {'R', 1, 300, 0, 200},   // regained: one long pulse
    {'V', 3, 60, 60, 200},   // rate mode: three short pulses
    {'P', 1, 150, 0, 200},   // position mode: one medium pulse
};
const Pattern *playing = 0;
uint8_t pulse;
unsigned long pattern_ms;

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
  pinMode(MOTOR_PIN, OUTPUT);
  analogWrite(MOTOR_PIN, 0);
  next_us = micros();
}

// Feedback lines from the host, read a byte at a time between samples.
char rx[24];
uint8_t rx_len;

uint8_t hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return 255;
}

// `$GF,<seq>,<p>*<CS>` with a good checksum starts pattern <p>; anything else is ignored.
void feedbackLine() {
  char *star = (char *)memchr(rx, '*', rx_len);
  if (rx_len < 10 || rx[0] != '$' || !star || star + 3 > rx + rx_len) return;
  uint8_t cs = 0;
  for (char *c = rx + 1; c < star; c++) cs ^= (uint8_t)*c;
  uint8_t hi = hexValue(star[1]), lo = hexValue(star[2]);
  if (hi == 255 || lo == 255 || cs != (uint8_t)(hi << 4 | lo)) return;
  if (strncmp(rx + 1, "GF,", 3) != 0 || star[-2] != ',') return;
  for (const Pattern &p : PATTERNS) {
    if (p.code == star[-1]) {
      playing = &p;
      pulse = 0;
      pattern_ms = millis();
    }
  }
}

void readFeedback() {
  while (Serial.available()) {
    char c = Serial.read();
    if (c == '\n' || c == '\r') {
      feedbackLine();
      rx_len = 0;
    } else if (rx_len < sizeof(rx)) {
      rx[rx_len++] = c;
    }
  }
}

// Drives the motor through the pattern playing, if any.
void playPattern() {
  if (!playing) return;
  unsigned long in = millis() - pattern_ms;
  unsigned long period = playing->on_ms + playing->off_ms;
  if (in >= period * playing->pulses) {
    analogWrite(MOTOR_PIN, 0);
    playing = 0;
    return;
  }
  analogWrite(MOTOR_PIN, in % period < playing->on_ms ? playing->strength : 0);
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
    readFeedback();
    playPattern();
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
