// cotilt-test-grab-screen OUT.png: saves the X server's whole screen (the
// package test's screenshot of the installed cotilt under xvfb-run) and prints
// its size and how many colours it holds; exits 1 if the screen is one colour.

#include <QGuiApplication>
#include <QImage>
#include <QPixmap>
#include <QScreen>
#include <QSet>

#include <cstdio>

int main(int argc, char** argv) {
    QGuiApplication app(argc, argv);
    if (argc != 2) {
        std::fprintf(stderr, "usage: cotilt-test-grab-screen OUT.png\n");
        return 2;
    }
    const QImage shot = QGuiApplication::primaryScreen()->grabWindow(0).toImage();
    if (shot.isNull() || !shot.save(QString::fromLocal8Bit(argv[1]), "PNG")) {
        std::fprintf(stderr, "cotilt-test-grab-screen: cannot grab or write %s\n", argv[1]);
        return 1;
    }
    QSet<QRgb> colours;
    for (int y = 0; y < shot.height(); y += 4)
        for (int x = 0; x < shot.width(); x += 4)
            colours.insert(shot.pixel(x, y));
    std::printf("screenshot %s: %dx%d, %lld colours\n", argv[1], shot.width(), shot.height(),
                static_cast<long long>(colours.size()));
    return colours.size() > 16 ? 0 : 1;
}
