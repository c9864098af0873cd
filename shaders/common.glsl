// Constants and helpers shared by every technique.

const float PI = 3.14159265358979323846;

// Clamp to [0, 1] (HLSL's saturate).
float saturate(float x) {
    return clamp(x, 0.0, 1.0);
}
