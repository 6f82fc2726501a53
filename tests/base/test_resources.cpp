// base::locateResources: the order of the places looked in, COTILT_RESOURCES,
// an installed tree beside the program, the source tree and its hiding, and an
// error that names every place looked at.

#include "cotilt/base/resources.h"

#include <QDir>
#include <QTemporaryDir>
#include <QtTest>

using cotilt::base::locateResources;

class TestResources : public QObject {
    Q_OBJECT

    // <root>/bin and, with `resources`, <root>/share/cotilt/{protocols,layouts}.
    static QString makePrefix(const QTemporaryDir& root, bool resources) {
        QDir(root.path()).mkpath("bin");
        if (resources) {
            QDir(root.path()).mkpath("share/cotilt/protocols");
            QDir(root.path()).mkpath("share/cotilt/layouts");
        }
        return root.filePath("bin");
    }

private slots:
    void init() {
        qunsetenv("COTILT_RESOURCES");
        qunsetenv("COTILT_NO_SOURCE_TREE");
    }

    void installedTreeBesideTheProgram() {
        QTemporaryDir root;
        const QString bin = makePrefix(root, true);
        const auto r = locateResources(bin);
        QVERIFY(r.found());
        QCOMPARE(r.dir, QDir::cleanPath(root.filePath("share/cotilt")));
    }

    void sourceTreeForABuildFolder() {
        QTemporaryDir root;
        const auto r = locateResources(makePrefix(root, false));
        QVERIFY(r.found());
        QCOMPARE(QDir(r.dir).canonicalPath(), QDir(COTILT_RESOURCES_DIR).canonicalPath());
    }

    void sourceTreeHiddenListsEveryPlace() {
        QTemporaryDir root;
        qputenv("COTILT_NO_SOURCE_TREE", "1");
        const auto r = locateResources(makePrefix(root, false));
        QVERIFY(!r.found());
        QCOMPARE(r.tried.size(), 3);
        const QString e = r.error();
        QVERIFY2(e.contains("COTILT_RESOURCES (not set)"), qPrintable(e));
        QVERIFY2(e.contains(QDir::cleanPath(root.filePath("share/cotilt"))), qPrintable(e));
        QVERIFY2(e.contains(COTILT_RESOURCES_DIR), qPrintable(e));
        QVERIFY2(e.contains("COTILT_NO_SOURCE_TREE=1"), qPrintable(e));
    }

    void environmentComesFirst() {
        QTemporaryDir root, other;
        const QString bin = makePrefix(root, true);
        makePrefix(other, true);
        qputenv("COTILT_RESOURCES", other.filePath("share/cotilt").toLocal8Bit());
        const auto r = locateResources(bin);
        QCOMPARE(r.dir, QDir::cleanPath(other.filePath("share/cotilt")));
    }

    void aWrongEnvironmentIsAnErrorNotAFallBack() {
        QTemporaryDir root;
        const QString bin = makePrefix(root, true);
        qputenv("COTILT_RESOURCES", root.filePath("nowhere").toLocal8Bit());
        const auto r = locateResources(bin);
        QVERIFY(!r.found());
        QVERIFY2(r.error().contains(root.filePath("nowhere")), qPrintable(r.error()));
        QVERIFY2(r.error().contains("COTILT_RESOURCES:"), qPrintable(r.error()));
    }

    void aFolderNeedsBothProtocolsAndLayouts() {
        QTemporaryDir root;
        QDir(root.path()).mkpath("share/cotilt/protocols");
        QDir(root.path()).mkpath("bin");
        qputenv("COTILT_NO_SOURCE_TREE", "1");
        QVERIFY(!locateResources(root.filePath("bin")).found());
    }
};

QTEST_GUILESS_MAIN(TestResources)
#include "test_resources.moc"
