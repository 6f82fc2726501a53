// cotilt: the experimenter's GUI. `cotilt [study.db]` opens a study file (or
// creates it when it does not exist yet).

#include "main_window.h"

#include "cotilt/app/records.h"

#include <QApplication>
#include <QCommandLineParser>
#include <QDir>
#include <QFileInfo>
#include <QMessageBox>

namespace {

// COTILT_RESOURCES, else the source tree's resources/ (a build run in place),
// else <prefix>/share/cotilt/resources beside an installed binary.
QString findResources() {
    const QString env = qEnvironmentVariable("COTILT_RESOURCES");
    if (!env.isEmpty())
        return env;
    const QString built = QStringLiteral(COTILT_RESOURCES_DIR);
    if (QFileInfo::exists(built + "/protocols"))
        return built;
    return QDir(QCoreApplication::applicationDirPath())
        .absoluteFilePath("../share/cotilt/resources");
}

} // namespace

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    QCoreApplication::setOrganizationName("cotilt");
    QCoreApplication::setApplicationName("cotilt");
    QCoreApplication::setApplicationVersion(COTILT_VERSION);
    QGuiApplication::setDesktopFileName("cotilt");
    cotilt::app::registerRecordMetaTypes();

    QCommandLineParser parser;
    parser.setApplicationDescription("The experimenter's window for human-robot collaborative "
                                     "learning studies on a tilting tray.");
    parser.addHelpOption();
    parser.addVersionOption();
    parser.addPositionalArgument("study", "A study file (.db) to open, created if missing.",
                                 "[study]");
    parser.process(app);

    const QString resources = findResources();
    if (!QFileInfo::exists(resources + "/protocols")) {
        QMessageBox::critical(nullptr, "cotilt",
                              QObject::tr("The protocols and layouts were not found in %1. Set "
                                          "COTILT_RESOURCES to the resources folder of cotilt.")
                                  .arg(QDir::toNativeSeparators(resources)));
        return 2;
    }

    cotilt::ui::MainWindow window(resources);
    window.show();
    if (!parser.positionalArguments().isEmpty()) {
        const QString path = parser.positionalArguments().first();
        QString why;
        if (!window.openStudy(path, !QFileInfo::exists(path), &why))
            QMessageBox::warning(&window, "cotilt", why);
    }
    return app.exec();
}
